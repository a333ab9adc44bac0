# services/: the deployment services (laptop side), each its own executable on DESIGN.md's topics.
add_subdirectory(policy)
add_subdirectory(reference)
add_subdirectory(odometry)
add_subdirectory(fusion)
