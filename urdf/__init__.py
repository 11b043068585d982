"""The models shipped with pingrasp (installed as ``pingrasp.models``; see README.md here)."""
