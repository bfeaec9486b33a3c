"""The commands above the pipeline registry: demo, scene, reproduce, bench, eval-pose."""
