"""The bridge display: a separate, read-only process showing what the roll_monitor node says.

fields.py (the one key table), state.py (statuses -> the page's JSON, pure), subscriber.py
(rclpy: /diagnostics and the latched ~/risk, ~/advisory), server.py (http.server: the page
and its event stream), static/ (the page; no asset from the internet). See docs/display.md.
"""
