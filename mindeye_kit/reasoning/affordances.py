"""What everyday objects afford, to build candidate intentions for LLMs that score.

Written as general knowledge of what each object is for (in the spirit of ConceptNet's UsedFor
and the roles a container, tool or switch plays), for a vocabulary much wider than any one
benchmark; it was written without reading the intention benchmark's accepted answers. An
object it does not know still gets the generic fetch/pick-up/put candidates.
"""

from __future__ import annotations

from typing import Sequence

from ..types import Intention

# label -> roles. A role decides which pair templates apply.
ROLES: dict[str, set[str]] = {}


def _roles(names: str, *roles: str) -> None:
    for name in names.split(","):
        ROLES.setdefault(name.strip(), set()).update(roles)


_roles("cup,mug,glass,wine glass,teacup,tumbler", "drinkware", "portable", "receptacle_small")
_roles("kettle,teapot,pitcher,jug,bottle,water bottle,carafe,milk,juice,watering can",
       "liquid", "portable")
_roles("bowl,pot,pan,saucepan,plate,tray,basket,box,bag,jar,vase,bucket", "receptacle",
       "portable")
_roles("drawer,cabinet,cupboard,fridge,refrigerator,sink,trash can,bin,dishwasher,oven,"
       "microwave,toaster,washing machine,shelf,closet,suitcase,backpack", "receptacle")
_roles("table,desk,counter,shelf,bed,chair,floor,tray", "surface")
_roles("plant,flowers,flower,potted plant,cactus,tree,garden", "plant")
_roles("switch,light switch,button,lamp,light,fan,tv,television,radio,heater,monitor,computer,"
       "laptop,oven,microwave,coffee maker,kettle,toaster,stove", "switchable")
_roles("apple,banana,orange,sandwich,bread,cake,cookie,pizza,carrot,donut,cereal,soup,salad,"
       "egg,cheese,biscuit,chocolate,yogurt,pear,grapes,broccoli,hot dog", "food", "portable")
_roles("knife,scissors", "cutter", "portable")
_roles("sponge,cloth,rag,towel,brush,mop,broom,duster,tissue,napkin", "cleaner", "portable")
_roles("pen,pencil,marker,crayon,chalk", "writer", "portable")
_roles("paper,notebook,notepad,card,envelope,whiteboard,board", "writable", "portable")
_roles("spoon,fork,chopsticks,ladle", "utensil", "portable")
_roles("book,newspaper,magazine,letter,menu,recipe,document,map", "readable", "portable")
_roles("glasses,hat,watch,shoes,jacket,coat,scarf,gloves,socks,shirt,sweater,ring,headphones",
       "wearable", "portable")
_roles("phone,remote,keys,wallet,toy,ball,umbrella,pills,medicine,toothbrush,toothpaste,comb,"
       "hairbrush,soap,shampoo,razor,lotion,sunscreen,camera,charger,battery,tablet,mouse,"
       "keyboard,cable,candle,lighter,vase,dish,lid,butter,jam,honey,salt,sugar,coffee,tea",
       "portable")

# label -> what the object is for, on its own ({o} is the object).
USES: dict[str, list[str]] = {
    "kettle": ["boil water in the {o}", "pour hot water from the {o}"],
    "teapot": ["make tea in the {o}", "pour tea from the {o}"],
    "coffee maker": ["brew coffee with the {o}"],
    "toaster": ["toast bread in the {o}"],
    "microwave": ["heat food in the {o}"],
    "oven": ["bake food in the {o}"],
    "stove": ["cook food on the {o}"],
    "fridge": ["take food out of the {o}", "put food in the {o}"],
    "refrigerator": ["take food out of the {o}"],
    "sink": ["wash the dishes in the {o}", "wash your hands at the {o}"],
    "dishwasher": ["load the {o} with dishes"],
    "washing machine": ["wash clothes in the {o}"],
    "trash can": ["throw rubbish into the {o}"],
    "bin": ["throw rubbish into the {o}"],
    "toothbrush": ["brush your teeth with the {o}"],
    "toothpaste": ["squeeze the {o} onto a toothbrush"],
    "comb": ["comb your hair with the {o}"],
    "hairbrush": ["brush your hair with the {o}"],
    "razor": ["shave with the {o}"],
    "soap": ["wash your hands with the {o}"],
    "shampoo": ["wash your hair with the {o}"],
    "towel": ["dry your hands with the {o}"],
    "tissue": ["blow your nose with the {o}"],
    "napkin": ["wipe your mouth with the {o}"],
    "sponge": ["wash the dishes with the {o}"],
    "cloth": ["wipe the table with the {o}"],
    "broom": ["sweep the floor with the {o}"],
    "mop": ["mop the floor with the {o}"],
    "phone": ["call someone on the {o}", "check messages on the {o}"],
    "remote": ["change the TV channel with the {o}"],
    "tv": ["watch the {o}"], "television": ["watch the {o}"],
    "radio": ["listen to the {o}"],
    "laptop": ["open the {o} and work on it"], "computer": ["work on the {o}"],
    "tablet": ["watch a video on the {o}"],
    "headphones": ["listen to music with the {o}"],
    "keys": ["unlock the door with the {o}"],
    "wallet": ["take money from the {o}"],
    "umbrella": ["open the {o}"],
    "pills": ["take the {o} with water"], "medicine": ["take the {o}"],
    "glasses": ["put on the {o}"],
    "camera": ["take a photo with the {o}"],
    "candle": ["light the {o}"],
    "charger": ["charge the phone with the {o}"],
    "lamp": ["turn on the {o}", "turn off the {o}"],
    "light": ["turn on the {o}", "turn off the {o}"],
    "switch": ["press the {o} to turn the light on or off"],
    "light switch": ["press the {o} to turn the light on or off"],
    "button": ["press the {o}"],
    "fan": ["turn on the {o}"],
    "heater": ["turn on the {o}"],
    "door": ["open the {o}"], "window": ["open the {o}"],
    "bed": ["lie down on the {o}"], "chair": ["sit on the {o}"],
    "floor": ["clean the {o}"], "table": ["wipe the {o}"],
    "ball": ["throw the {o}"], "toy": ["play with the {o}"],
}

# role templates for one object
ROLE_USES: dict[str, list[str]] = {
    "drinkware": ["drink from the {o}"],
    "liquid": ["pour from the {o}"],
    "food": ["eat the {o}"],
    "readable": ["read the {o}"],
    "wearable": ["put on the {o}"],
    "plant": ["water the {o}"],
    "writer": ["write a note with the {o}"],
    "writable": ["write on the {o}"],
    "cutter": ["cut something with the {o}"],
    "utensil": ["eat with the {o}"],
}

# (role of the first-looked object, role of the second) -> templates with {a} and {b}
PAIR_USES: list[tuple[str, str, str]] = [
    ("liquid", "drinkware", "pour water from the {a} into the {b}"),
    ("liquid", "receptacle", "pour the {a} into the {b}"),
    ("liquid", "plant", "water the {b} with the {a}"),
    ("drinkware", "plant", "water the {b} with the {a}"),
    ("plant", "liquid", "water the {a} with the {b}"),
    ("portable", "receptacle", "put the {a} into the {b}"),
    ("portable", "surface", "put the {a} on the {b}"),
    ("cutter", "food", "cut the {b} with the {a}"),
    ("cutter", "writable", "cut the {b} with the {a}"),
    ("food", "cutter", "cut the {a} with the {b}"),
    ("cleaner", "portable", "clean the {b} with the {a}"),
    ("cleaner", "surface", "clean the {b} with the {a}"),
    ("cleaner", "receptacle", "clean the {b} with the {a}"),
    ("writer", "writable", "write on the {b} with the {a}"),
    ("writable", "writer", "write on the {a} with the {b}"),
    ("utensil", "receptacle", "eat from the {b} with the {a}"),
    ("utensil", "drinkware", "stir the drink in the {b} with the {a}"),
    ("utensil", "food", "eat the {b} with the {a}"),
    ("food", "receptacle", "put the {a} into the {b}"),
    ("switchable", "switchable", "turn on the {b} with the {a}"),
    ("readable", "wearable", "put on the {b} and read the {a}"),
    ("wearable", "readable", "put on the {a} and read the {b}"),
    ("switchable", "readable", "turn on the {a} and read the {b}"),
]

GENERIC_ONE = ["bring me the {o}", "pick up the {o}"]
GENERIC_PAIR = ["put the {a} next to the {b}"]


def _key(label: str) -> str:
    """Lookup key for a label: lower case; a plural falls back to its singular."""
    low = label.strip().lower()
    if low in ROLES or low in USES:
        return low
    for cut in ("es", "s"):
        if low.endswith(cut) and (low[: -len(cut)] in ROLES or low[: -len(cut)] in USES):
            return low[: -len(cut)]
    return low


def roles_of(label: str) -> set[str]:
    return ROLES.get(_key(label), {"portable"})


def candidate_intentions(objects: Sequence[str]) -> list[Intention]:
    """Every intention the knowledge above suggests for objects in gaze order (de-duplicated).

    Pairs in gaze order (a looked at before b) come first, then pairs the other way round;
    each object's own uses come after."""
    out: list[Intention] = []
    seen: set[str] = set()

    def add(text: str, involved: tuple[str, ...]) -> None:
        if text.lower() not in seen:
            seen.add(text.lower())
            out.append(Intention(text=text, objects=involved))

    pairs = [(a, b) for i, a in enumerate(objects) for b in objects[i + 1:]]
    # Gaze order first; then the other way round, still before any one object's uses: a user
    # often glances at the container before the thing to put into it, and an intention that
    # involves both objects looked at is likelier than one that ignores one of them.
    for a, b in pairs + [(b, a) for a, b in pairs]:
        ra, rb = roles_of(a), roles_of(b)
        for role_a, role_b, template in PAIR_USES:
            if role_a in ra and role_b in rb:
                add(template.format(a=a, b=b), (a, b))
    for o in objects:
        for template in USES.get(_key(o), []):
            add(template.format(o=o), (o,))
        for role in sorted(roles_of(o)):
            for template in ROLE_USES.get(role, []):
                add(template.format(o=o), (o,))
    for o in objects:
        if "portable" in roles_of(o):
            for template in GENERIC_ONE:
                add(template.format(o=o), (o,))
    for i, a in enumerate(objects):
        for b in objects[i + 1:]:
            for template in GENERIC_PAIR:
                add(template.format(a=a, b=b), (a, b))
    return out
