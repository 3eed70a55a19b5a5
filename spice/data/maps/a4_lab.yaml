# The 2023 lab's map (docs/lab.md) with one change: free_thresh 0.25 -> 0.196.
# The PGM marks unknown as 205, p = (255 - 205) / 255 = 0.196; with 0.25 map_server's
# trinary rule would load every unknown pixel as FREE (the nav2 Humble map_saver bug
# fixed upstream in ros-navigation/navigation2#5278, which now writes 0.196).
image: a4_lab.pgm
mode: trinary
resolution: 0.05
origin: [0, 0, 0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
