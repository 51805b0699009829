# tests/unit/dog: filled in by its issue's work (see the folder README).
