"""The three papers' pipelines, one package each, registered once in :mod:`drake_grasp.pipelines.registry`. Pipelines never import each other."""
