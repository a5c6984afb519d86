"""Reasoning questions for Chair."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "sit": (
        Q("I've been standing all day at the party; where on this chair do I rest my bottom?",
          "After hours on my feet at the party, which part of the chair do I plop down on?"),
        Q("Where should I put a cushion on this chair so my hips stay comfy during a long dinner?",
          "For a long dinner, which part of the chair gets the soft pad that goes under my hips?"),
        Q("A toddler needs a booster on this chair to reach the table; where does the booster go?",
          "So the kid can reach the table, on which part of the chair do I set the booster?"),
        Q("The chair got wet in the rain; which part should I dry before I sit on it?",
          "It rained on the chair; which surface do I wipe so my trousers stay dry when I take a "
          "seat?"),
        Q("Which part of this chair is flat and level so a person's thighs can rest on it?",
          "What horizontal surface of the chair carries my thighs and bottom when I'm seated?"),
        Q("Guests are coming; which part of each chair should I brush the crumbs off before they "
          "settle in?",
          "Before people take their places, where on the chairs do I sweep away the crumbs?"),
        Q("My grandma's knees are tired after the walk; where on this chair should she settle "
          "down?",
          "Grandma is worn out from walking; which part of the chair does she lower herself onto?"),
        Q("In musical chairs, which part of the chair do the kids race to land their bottoms on?",
          "When the music stops, where on the chair do the children try to plant themselves?"),
        Q("Which part of this chair gets worn shiny from years of people's trousers rubbing on it?",
          "Decades of trousers have polished one area of the chair smooth; which area is it?"),
        Q("A robot must pose a doll on this chair as if seated; where do the doll's hips go?",
          "To arrange a doll in a seated pose on the chair, on which part should its hips be set?"),
    ),
    "support": (
        Q("My lower back aches after hours of typing; which part of the chair should I lean "
          "against?",
          "After a long session at the keyboard my back hurts; what part of the chair can it rest "
          "on?"),
        Q("Where should I put a lumbar pillow on this chair to keep my spine upright?",
          "To keep my posture straight, which part of the chair gets the small lower-back "
          "cushion?"),
        Q("Where on this chair can my grandfather brace his forearms to help himself stand up?",
          "Grandpa needs somewhere to lean his arms when rising; which part of the chair serves "
          "that?"),
        Q("I want to recline after dinner; which part of the chair takes the weight of my "
          "shoulders?",
          "Leaning back to unwind after a meal, which part of the chair holds up my shoulders?"),
        Q("Where do I rest my elbows on this chair while reading a heavy book?",
          "Holding a big book for an hour, which part of the chair gives my elbows a place to "
          "rest?"),
        Q("When I hang my jacket over the chair, which part does the jacket drape across?",
          "Draping my coat on the chair so it doesn't wrinkle, what part is it hung over?"),
        Q("Which part of the chair keeps me from tipping backward when I lean back to stretch?",
          "Stretching backward in the chair, what part stops me from falling over behind me?"),
        Q("A nurse wants the patient propped up straight in this chair; what should their back "
          "rest on?",
          "To keep a patient upright, which part of the chair do they lean their back into?"),
        Q("Which part of this chair is designed to support my back rather than my bottom?",
          "What part of the chair is there to brace my back and not to hold my bottom?"),
        Q("During a long video call my arms get tired; where on the chair can they rest?",
          "Which part of this chair gives my weary arms somewhere to lie during a lengthy call?"),
    ),
    "move": (
        Q("I need to slide this chair closer to the table; which part scrapes along the floor?",
          "Scooting the chair toward the table, what part drags across the floorboards?"),
        Q("Where should I stick felt pads on this chair so dragging it won't scratch the hardwood?",
          "To protect the wooden floor when the chair is shifted, which parts get the felt pads?"),
        Q("Which part of the office chair has the little wheels that let it roll across the room?",
          "The office chair glides around on casters; which part are they attached to?"),
        Q("The chair squeals on the tiles every time I shift it; which part is making the noise?",
          "Each time I drag the chair it screeches on the tile floor; which part is rubbing?"),
        Q("I'm rearranging the dining room; which part of each chair bumps over the rug as I drag "
          "it?",
          "Relocating chairs around the dining room, which part of them catches on the carpet?"),
        Q("Which part of the chair should glide smoothly so I can roll back from my desk?",
          "To scoot away from the desk easily, which part of the chair needs to slide freely?"),
        Q("A robot will reposition this chair by sliding it; which part contacts the ground during "
          "the slide?",
          "When the robot shifts the chair along the ground, which part rubs on the floor?"),
        Q("How does this chair move across the floor, and which part does the rolling or sliding?",
          "Which part of the chair actually rolls or slides when the chair changes place?"),
        Q("I want to drag this chair over the carpet without snagging it; which parts need "
          "sliders?",
          "Which parts of the chair need glide caps so it slides over carpet without catching?"),
        Q("The chair rolls away whenever I stand up; which part should I lock or brake?",
          "My chair keeps drifting off when I get up; which part needs its brakes set?"),
    ),
}
