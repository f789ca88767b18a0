"""Figures: what people would rather look at than numbers. Matplotlib, drawn off-screen."""
