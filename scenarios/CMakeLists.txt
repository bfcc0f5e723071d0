# Owned by the scenarios/ library; targets are added here as the folder gains code.
