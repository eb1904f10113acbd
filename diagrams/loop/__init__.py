"""Building the loop: the one closed-loop builder (`closed_loop`), the planned pick-and-
place (`task`, cached) and the Meshcat replay (`replay`)."""
