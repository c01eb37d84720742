"""Python demonstration selectors the tests configure (tests/plugins/demo_selector/python)."""
import mic


class OneDemo:
    def __init__(self, params, context):
        self.demo = mic.Demonstration()
        self.demo.key = "walk to the sofa"
        self.demo.steps = ["Step 1: leave the room", "Step 2: stop at the sofa"]
        self.demo.origin = "fixture"
        self.demo.index = 7

    def select(self, episode, n):
        match = mic.DemoMatch()
        match.demo = self.demo
        match.score = 0.5
        return [match][:n]
