# tests/unit/dog_sim: filled in by its issue's work.
