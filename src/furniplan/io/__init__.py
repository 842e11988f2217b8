"""Files furniplan writes for other programs: exports for robot cells."""
