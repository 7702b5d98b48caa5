# ROS map_server map of the Willow Garage office: ROS Stage's willow-full-0.05.pgm
# (package navigation_stage, stage_config/maps/, ros-planning/navigation_tutorials; BSD
# licence), 1165 x 945 pixels at 0.05 m. The YAML is the usual one for it (none ships).
image: willow-full-0.05.pgm
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
