"""Rooms and doors of a whole occupancy map: the network tiled over it (:mod:`.network`), its graph turned
into a label image (:mod:`.labels`), the baselines (:mod:`.baselines`), the room-segmentation score
(:mod:`.score`) and the files written (:mod:`.outputs`)."""
