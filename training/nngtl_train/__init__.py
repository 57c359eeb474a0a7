"""Training, export and evaluation of PathNet and StateNet for nngtl (see training/README.md)."""
