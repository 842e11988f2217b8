"""Two-arm planning: the one loop over resting pose × order × attempt
(``orchestrator``), each part picked, carried, held and placed, and the public
``plan_two_arm_assembly`` (``planner``).
"""
