# Invented 2026-12-22 after the pose-class code was final (b13357a: the segment labelling); never
# rendered for a dataset before. Run once: `drake-grasp reproduce pose-class --seed 20270224 --workers 2
# --test-lights docs/lights/invented_2026-12-22b.yaml`.
overcast_skylight:
- {type: directional, frame: world, intensity: 0.7, direction: [-0.3, 0.6, -0.75], color: {rgba: [0.86, 0.9, 1.0, 1.0]}}
- {type: directional, frame: world, intensity: 0.25, direction: [0.5, -0.2, -0.85]}
warm_pendant:
- {type: point, frame: world, intensity: 1.0, position: [0.6, 0.25, 1.5], attenuation_values: [1.0, 0.0, 0.0], color: {rgba: [1.0, 0.85, 0.66, 1.0]}}
- {type: directional, frame: camera, intensity: 0.18, direction: [0.0, 0.0, 1.0]}
magenta_stage_spot:
- {type: spot, frame: world, intensity: 0.9, position: [0.3, -0.4, 2.0], direction: [0.05, 0.15, -1.0], cone_angle: 40, attenuation_values: [1.0, 0.0, 0.0], color: {rgba: [1.0, 0.84, 0.95, 1.0]}}
- {type: directional, frame: world, intensity: 0.15, direction: [0.0, 0.3, -1.0]}
