"""Model fidelity: the published piecewise MMG model as a reference, and the report that
measures the smoothed model against it (docs/fidelity.md)."""
