# Cross-layer tests (CLI, contracts) live here; unit tests sit beside their code.
