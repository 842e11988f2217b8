"""furniplan.sim"""
