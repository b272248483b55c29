"""catpose.evaluation."""
