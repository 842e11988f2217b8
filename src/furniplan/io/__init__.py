"""Files furniplan writes and reads: plan.json (its JSON form, schema and checks), a
plan's files as one set, and exports for robot cells (``export/``)."""
