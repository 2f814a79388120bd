"""Controllers: pure ``(parameters, state, reference, memory) → (command, memory)`` functions."""
