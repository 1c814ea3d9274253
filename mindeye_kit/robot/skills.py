"""The standard skills of the paper's robot, as the planner and plan validation see them.

Backends declare these (or a subset, or more). Argument types: `object` is the label of an
object in the scene, `location` is a named location (see LOCATIONS) or an object label.
"""

from ..types import Skill, SkillArg

LOCATIONS = ("home", "handover", "table")

# What each named location means, for planners (and people) reading the declarations.
LOCATION_DESCRIPTIONS = {
    "home": "the arm's rest pose",
    "handover": "the hand-over zone in front of the user, where the robot gives the user things",
    "table": "the held object's own place on the table",
}

STANDARD_SKILLS: list[Skill] = [
    Skill("locate", (SkillArg("object", "object", "the object to find"),),
          "Find an object in the scene with the robot camera and report its position."),
    Skill("grasp", (SkillArg("object", "object", "the object to pick up"),),
          "Move to the object, close the gripper on it and lift it."),
    Skill("place", (SkillArg("object", "object", "the object held in the gripper"),
                    SkillArg("target", "location", "where to put it: an object or a location")),
          "Put the held object onto or into the target and release it."),
    Skill("move_to", (SkillArg("location", "location", "an object or a named location"),),
          "Move the gripper above a location."),
    Skill("pour", (SkillArg("source", "object", "the held container to pour from"),
                   SkillArg("target", "object", "the container to pour into")),
          "Tilt the held source container over the target so its contents flow into it."),
    Skill("toggle", (SkillArg("object", "object", "the switch to press"),),
          "Press a switch or button to flip its state."),
    Skill("water", (SkillArg("plant", "object", "the plant to water"),),
          "Composite: grasp the watering can, hold its spout over the plant, tilt, put it back."),
    Skill("open_gripper", (), "Open the gripper."),
    Skill("close_gripper", (), "Close the gripper."),
    Skill("go_home", (), "Return the arm to its home pose."),
]


def skill_by_name(skills: list[Skill]) -> dict[str, Skill]:
    return {skill.name: skill for skill in skills}
