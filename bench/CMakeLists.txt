# Owned by the bench/ library; targets are added here as the folder gains code.
