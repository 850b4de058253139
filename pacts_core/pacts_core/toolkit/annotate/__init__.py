"""`pacts annotate`: keyframe annotation of LeRobot datasets in the browser."""
