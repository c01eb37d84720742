"""Python perceivers the tests configure (tests/plugins/perceiver/python)."""
import mic


class CountsObjects:
    """Room "kitchen" where many objects are in view, else "hallway"; the object ids as labels."""
    params = {"many": 10}

    def __init__(self, params, context):
        self.many = params["many"]

    def perceive(self, obs):
        p = mic.Perception()
        p.room = "kitchen" if len(obs.objects) >= self.many else "hallway"
        p.room_score = 1.0
        p.objects = [mic.ScoredLabel(f"object {o.obj_id}", 1.0) for o in obs.objects[:3]]
        return p


class Wrong:
    def __init__(self, params, context):
        pass

    def perceive(self, obs):
        return {"room": "kitchen"}
