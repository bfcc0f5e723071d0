# Owned by the sim/ library; targets are added here as the folder gains code.
