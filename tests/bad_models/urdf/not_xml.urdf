This is a robot, not XML.
