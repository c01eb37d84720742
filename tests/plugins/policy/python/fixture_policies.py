"""Python policies the tests configure (tests/plugins/policy/python)."""
import mic


class ShortestPath:
    """The C++ `oracle` policy, in Python: the next hop toward the goal, then STOP on the true object."""
    capabilities = {"reads_oracle"}

    def __init__(self, params, context):
        self.oracle = context.oracle()

    def begin_episode(self, episode, w):
        self.truth = self.oracle.ground_truth(episode.instr_id)

    def act(self, obs, perception, w):
        goal = self.truth.path[-1]
        if obs.viewpoint == goal:
            return mic.Action.stop(self.truth.obj_id)
        return mic.Action.move(self.oracle.shortest_path(obs.scan, obs.viewpoint, goal)[1])


class Undeclared(ShortestPath):
    """Asks for the oracle without declaring it anywhere."""
    capabilities = set()


class ReturnsNothing:
    def __init__(self, params, context):
        pass

    def begin_episode(self, episode, w):
        pass

    def act(self, obs, perception, w):
        return None


class ServerDown(ReturnsNothing):
    def act(self, obs, perception, w):
        raise mic.InfrastructureError("model server unreachable")
