# Catadioptric camera calibration (docs/hw.md, version 1): the MirrorCalibration
# fields of robot/measurements.h. Example numbers for a 640x480 camera under an
# equiangular mirror; measure your own.
version: 1
alpha: 5.0            # mirror gain
r0: 0.04              # m, pinhole to mirror apex
focal: 300            # px
center_u: 320         # px, mirror axis column
center_v: 240         # px, mirror axis row
radius_min: 40        # px, inner radius of the usable ring
radius_max: 230       # px, outer radius
heading_offset: 0     # rad, image azimuth of the base's +x axis
