"""furniplan.output"""
