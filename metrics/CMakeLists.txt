# Owned by the metrics/ library; targets are added here as the folder gains code.
