# Owned by the apps/ library; targets are added here as the folder gains code.
