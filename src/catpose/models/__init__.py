"""catpose.models."""
