"""trained-grasp (Chowdhury et al.): taught relative grasps X_OG = X_BO^-1 X_BG on a dual-arm PR2-like humanoid."""
