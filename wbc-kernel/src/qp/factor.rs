//! Dense factorisation kernels: Cholesky, triangular inverse, Givens rotations.
