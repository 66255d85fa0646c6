# Nav2 map_server map of the house floor plan of the PyPI package rtb-data 2.0.0
# (Robotics Toolbox for Python data files, MIT licence, copyright Peter Corke),
# rtbdata/data/house.mat 'floorplan', 596 x 397 cells, converted cell for cell by
# tools/make_grid_map.py; the cell size (0.05 m) is our choice, the toolbox gives none.
image: house.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.25
# chase_planner's scenario (map_server ignores this key): chaser in the toolbox's
# 'living' place, target in 'br1', the target stays in the plan's extent
scenario:
  chaser: [11.025, 10.025]
  target: [2.525, 11.025]
  bounds: [0.0, 0.0, 29.8, 19.85]
