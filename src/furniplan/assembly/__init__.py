"""furniplan.assembly"""
