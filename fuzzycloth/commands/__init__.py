"""CLI commands whose parser must be built without importing what they run: each module here
defines a command's arguments (`register(sub)`) and imports its job only when the command runs."""
