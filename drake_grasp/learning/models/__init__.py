"""The networks, one file a family: the MPCNN (pose-class) and the grasp-rectangle networks."""
