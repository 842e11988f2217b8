"""Where a part waits on the floor to be picked: how it rests stable with the
tool's way in free (``resting``), the staging poses on a ``StagingFloor``
(``staging``) within the arms' limits (``staging_limits``), and the
``--staging`` file (``staging_file``).
"""
