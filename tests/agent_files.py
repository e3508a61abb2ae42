"""Agent files the tests write to a temporary folder and load by path, as a third party's would be."""

TURNER_FILE = '''
import numpy as np

class Turner:
    """Drives forward at half speed, turning at the constant rate its constructor is given."""

    def __init__(self, turn=0.0):
        self.turn = float(turn)

    def reset(self, seed=None):
        pass

    def act(self, observation):
        return np.array([0.5, self.turn], dtype=np.float32)

AN_INSTANCE = Turner()
'''
