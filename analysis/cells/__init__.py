"""What runs one cell of each geometry, and its surface: the quasi-2D cell and the 3D layer."""
