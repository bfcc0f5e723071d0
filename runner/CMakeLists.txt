# Owned by the runner/ library; targets are added here as the folder gains code.
