# spancal_acquire: cameras (Aravis), triggering and GPIO. Never includes calib/ or daemon/.
# Sources are added by the acquire work (issue 4).
