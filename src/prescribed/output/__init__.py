"""Files, figures and text: atomic writes, plots and number formatting."""
