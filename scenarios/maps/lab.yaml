# ROS map_server map of a small lab (drawn for tmpnav, not a scan).
image: lab.pgm
resolution: 0.1
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
