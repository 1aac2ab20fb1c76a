"""The live 3D view: a viser scene built from the simulation's own geometry, fed by snapshots.

``service.Viewer`` runs viser on loopback beside the API; ``relay`` serves viser's client and
relays its WebSocket under the API's origin (``/viewer/``), so one port serves everything.
"""
