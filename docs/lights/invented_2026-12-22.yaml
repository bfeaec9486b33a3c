# Invented 2026-12-22 after the pose-class code was final (b2e02f1); never rendered for a dataset before.
window_daylight:
- {type: directional, frame: world, intensity: 0.85, direction: [0.9, 0.25, -0.45], color: {rgba: [0.9, 0.95, 1.0, 1.0]}}
- {type: directional, frame: camera, intensity: 0.12, direction: [0.0, 0.0, 1.0]}
desk_lamp:
- {type: point, frame: world, intensity: 1.1, position: [0.45, -0.35, 1.25], attenuation_values: [1.0, 0.0, 0.0], color: {rgba: [1.0, 0.78, 0.56, 1.0]}}
- {type: directional, frame: world, intensity: 0.2, direction: [0.0, 0.0, -1.0]}
fluorescent_spot:
- {type: spot, frame: world, intensity: 0.95, position: [0.0, 0.1, 2.2], direction: [0.05, -0.05, -1.0], cone_angle: 35, attenuation_values: [1.0, 0.0, 0.0], color: {rgba: [0.88, 1.0, 0.86, 1.0]}}
- {type: directional, frame: camera, intensity: 0.15, direction: [0.0, 0.0, 1.0]}
