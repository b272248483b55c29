"""catpose.engine."""
