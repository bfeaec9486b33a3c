# Invented 2026-12-22 after the pose-class code was final (91791e2: the lamp-fitted dictionary and the shifted
# put-down); never rendered for a dataset before. Run once: `drake-grasp reproduce pose-class --seed 20270225
# --workers 2 --test-lights docs/lights/invented_2026-12-22c.yaml`.
north_window_cold:
- {type: directional, frame: world, intensity: 0.75, direction: [-0.8, -0.1, -0.6], color: {rgba: [0.8, 0.88, 1.0, 1.0]}}
- {type: directional, frame: camera, intensity: 0.1, direction: [0.0, 0.0, 1.0]}
amber_track_spot:
- {type: spot, frame: world, intensity: 1.05, position: [-0.2, 0.3, 1.8], direction: [0.35, -0.3, -1.0], cone_angle: 30, attenuation_values: [1.0, 0.0, 0.0], color: {rgba: [1.0, 0.8, 0.5, 1.0]}}
- {type: point, frame: world, intensity: 0.25, position: [0.5, -0.8, 1.4], attenuation_values: [1.0, 0.0, 0.0]}
dim_bulb_pair:
- {type: point, frame: world, intensity: 0.55, position: [0.1, 0.5, 1.35], attenuation_values: [1.0, 0.0, 0.0], color: {rgba: [1.0, 0.9, 0.75, 1.0]}}
- {type: point, frame: world, intensity: 0.45, position: [0.35, -0.45, 1.5], attenuation_values: [1.0, 0.0, 0.0], color: {rgba: [0.95, 0.95, 1.0, 1.0]}}
