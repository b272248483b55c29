"""catpose.inference."""
