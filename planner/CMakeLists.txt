# Owned by the planner/ library; targets are added here as the folder gains code.
