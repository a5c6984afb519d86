"""Reasoning questions for StorageFurniture."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "open": (
        Q("I need a clean towel from the linen cabinet; what do I pull first to reach it?",
          "To get a towel out of this cupboard, which part must I get out of the way to reach "
          "inside?"),
        Q("Which part of the wardrobe do I swing aside to pick out a shirt?",
          "Choosing a shirt to put on, what part of the closet cabinet must I swing back first?"),
        Q("The toddler keeps getting into the cleaning supplies; which part of this cabinet needs "
          "a child lock?",
          "To keep kids away from the bleach in the cupboard, where should the safety latch go?"),
        Q("I want a pair of socks from the dresser; which part do I slide out toward me?",
          "Getting socks from this chest of drawers, what part do I draw outward?"),
        Q("The plates are put away in this sideboard; which part must I move before I can reach "
          "them?",
          "To reach the dishes stored in the sideboard, what do I get out of the way first?"),
        Q("A robot needs a book from a glass-fronted bookcase; which part should it swing out "
          "first?",
          "Before the robot can take a book from the bookcase with glass panels, what must it "
          "swing back?"),
        Q("I hear something rattling inside the cupboard; which part do I move to look in?",
          "Something is clattering in the cabinet; what do I swing or slide to peek inside?"),
        Q("Which part of the filing cabinet do I roll out to find last year's tax papers?",
          "To dig out old tax forms from the file cabinet, what part slides out?"),
        Q("My arms are full of laundry; which part of the dresser can I nudge shut with my hip?",
          "Hands full of clothes, what part of the chest of drawers do I bump closed with my hip?"),
        Q("At night I want a blanket from the wardrobe quietly; which part do I ease open slowly?",
          "Fetching a blanket from the wardrobe without waking anyone, which part do I swing back "
          "very gently?"),
    ),
    "contain": (
        Q("Where inside this cabinet should I put the canned food?",
          "Which part of the cupboard will hold the tins once I put them away?"),
        Q("I'm moving house; which part of the dresser do I need to empty before carrying it?",
          "Before my friends carry off the chest of drawers, what part must be cleared of "
          "clothes?"),
        Q("Which part of this bookcase will hold my collection of novels?",
          "Where on the bookcase do all my paperbacks go?"),
        Q("Where inside the wardrobe do my winter jumpers go when I put them away?",
          "Putting away my woolly sweaters for the season, which part of the wardrobe takes them?"),
        Q("Which part of this cabinet should I check for mold after storing damp towels?",
          "After damp towels sat in the cupboard for a week, where should I look for mildew?"),
        Q("A robot is tidying up toys; which part of the storage cabinet should it drop them into?",
          "Where inside the toy cupboard should the robot place all the scattered toys?"),
        Q("How many board games fit depends on the size of which part of this cupboard?",
          "The number of games I can stash here is limited by what part of the cabinet?"),
        Q("I want to hide a birthday present from the kids; where in the wardrobe does it go?",
          "To keep a gift out of sight of the children, which part of the closet should it be "
          "tucked into?"),
        Q("Which part of the bathroom cabinet keeps my medicines safe from the shower steam?",
          "Where in the bathroom cupboard do the pills stay protected from moisture?"),
        Q("Where does the folded laundry end up inside this chest of drawers?",
          "Once the clothes are folded, which part of the dresser do they go into?"),
    ),
}
