"""keyword, in Python: the C++ example examples/keyword_planner ported line for
line, used from a YAML matrix as {name: python, params: {class: keyword_planner:KeywordPlanner}}.

W_G from a keyword match: the first known object named in W_I, and its usual
room. "Empty the washing machine on level one" -> Goal(object="washing machine",
room="laundry room"). An instruction that names no known object gets no W_G.
"""
import re

import mic

OBJECTS = [
    "washing machine=laundry room", "dryer=laundry room", "towel=bathroom", "toilet=bathroom",
    "bathtub=bathroom", "shower=bathroom", "sink=bathroom", "mirror=bathroom",
    "pillow=bedroom", "bed=bedroom", "refrigerator=kitchen", "fridge=kitchen",
    "oven=kitchen", "stove=kitchen", "dishwasher=kitchen", "sofa=living room",
    "couch=living room", "fireplace=living room", "television=living room",
    "dining table=dining room", "desk=office", "bookshelf=office", "plant=living room",
    "picture=hallway", "car=garage",
]


def words(text):
    """Lower-cased alphanumeric words, as mic's text helpers split them."""
    return re.findall(r"[a-z0-9]+", text.lower())


def same_word(said, known):
    """'towels' and 'boxes' name a towel and a box."""
    return said in (known, known + "s", known + "es")


class KeywordPlanner:
    params = {"mention_room": True}  # name -> default: mic checks `args: [mention_room=false]` against it

    def __init__(self, params, context):
        self.mention_room = params["mention_room"]
        self.table = [(obj, room, words(obj)) for obj, room in (item.split("=") for item in OBJECTS)]

    def begin_episode(self, episode, w, prompts):
        said = words(episode.instruction)
        best, best_at = None, 0
        # The longest match wins ("washing machine" over "machine"), then the earliest.
        for entry in self.table:
            known = entry[2]
            for at in range(len(said) - len(known) + 1):
                if all(same_word(said[at + k], known[k]) for k in range(len(known))):
                    if best is None or len(known) > len(best[2]) or (len(known) == len(best[2]) and at < best_at):
                        best, best_at = entry, at
                    break
        if best is not None:
            w.goal = mic.Goal(object=best[0], room=best[1] if self.mention_room else "", source="keyword")
