"""pose-class (Yu et al.): Zhang calibration, K-means colour segmentation and an MPCNN over 44 pose classes on a 7-DOF LWA 4D-like arm."""
