# docker compose up -d: the twin on http://127.0.0.1:8000, its runs kept in a named volume.
# The server refuses to listen beyond loopback without a token: put ROVERTWIN_TOKEN=... in
# a .env file beside this one (or export it) before starting.
services:
  rovertwin:
    build: .
    image: rovertwin:latest
    restart: unless-stopped
    ports:
      - "127.0.0.1:8000:8000"
    environment:
      ROVERTWIN_TOKEN: ${ROVERTWIN_TOKEN:?set ROVERTWIN_TOKEN (e.g. in .env) to a secret}
      ROVERTWIN_SCENARIO: ${ROVERTWIN_SCENARIO:-path1}
      ROVERTWIN_TIME_SCALE: ${ROVERTWIN_TIME_SCALE:-1.0}
    volumes:
      - rovertwin-data:/data
    stop_grace_period: 15s

volumes:
  rovertwin-data:
