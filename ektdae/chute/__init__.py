"""The vertical chute: a solve (start, Newton, branch, verified Record), its check, and the families."""
