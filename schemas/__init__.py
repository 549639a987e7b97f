"""JSON Schemas of the task file (task.schema.json) and of the plan manifest (plan.schema.json), shipped as package
data."""
