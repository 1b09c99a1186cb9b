"""The farmer-side mirror: a live web page of the field, its robots (real and simulated) and their work.

Robots connect over WebSocket and stream the fleet protocol's Hello and Telemetry plus two mirror messages
(`protocol`: a work report, camera frames); the server (`server`) keeps the state (`state`, pure), serves the page
(`static/`), `/api/state`, each robot's latest frame and the twin's camera view of any robot (`twin`, rendered in a
PyBullet copy of the field), and pushes batched updates to browsers. `client` is the robot side used by
`agritwin run --mirror`; `run_feed` turns a simulated run into its messages; `replay` plays a recorded
trajectory.csv into the page. See docs/mirror.md.
"""
