"""Geometry shared by the stages: tessellations of B-rep parts (one `PartMesh`) and the mesh
self-intersection search.  Lengths in mm."""
