"""Scene builders and plots for the book's chapters, one module per exam exercise."""
