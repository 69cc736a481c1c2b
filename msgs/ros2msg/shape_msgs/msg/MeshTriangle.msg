# Definition of a triangle's vertices.

uint32[3] vertex_indices
