"""catpose.viz."""
