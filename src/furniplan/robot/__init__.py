"""furniplan.robot"""
