"""`roll-monitor fleet`: every voyage of a fleet's recordings analysed on Dask into tables and a report.

discover (the tree -> voyages and their content hashes), engine (the one call into the replay),
tasks (one voyage -> rows, no Dask), run (skip what is done, execute, merge), table (Parquet and
CSV), report (the fleet PNG). docs/fleet.md describes the layout, the tables and the exit codes.
"""
