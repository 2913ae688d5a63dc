"""Episodes, metrics, figures and the paper's protocol."""
