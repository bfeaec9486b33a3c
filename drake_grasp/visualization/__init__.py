"""Drawing: detections on camera images, frames in Meshcat, plots of results."""
