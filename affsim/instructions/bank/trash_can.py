"""Reasoning questions for TrashCan."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "contain": (
        Q("Where do the banana peels end up when I toss them into this trash can?",
          "Throwing banana peels in the trash can, where do they land and stay?"),
        Q("Which part of the trash can should the fresh liner bag sit inside?",
          "Putting in a new garbage bag, which part of the bin does the bag line?"),
        Q("The bin stinks of old fish; which part inside should I scrub with bleach?",
          "A rotten smell is coming from the trash can; what inner part needs a bleach scrub?"),
        Q("How much rubbish this trash can takes depends on the size of which part?",
          "The amount of garbage the bin can take is decided by which of its parts?"),
        Q("Where in this bin do the recyclables stay until collection day?",
          "Until the recycling truck comes, which part of the bin keeps the bottles and cans?"),
        Q("Which part of the trash can holds the kitchen waste until I take it out?",
          "Until I carry it to the curb, what part of the trash can keeps the kitchen scraps?"),
        Q("A robot drops an empty soda can into this bin; where should the can end up?",
          "When the robot throws a soda can away in the bin, into which part does it fall?"),
        Q("Which part of this garbage can fills up fastest during a busy week at the office?",
          "After a hectic office week, what part of the garbage can is crammed full?"),
        Q("Where inside the wastebasket do all the crumpled drafts pile up as I write?",
          "Balling up failed drafts while writing, where in the wastebasket do they collect?"),
        Q("Which part of this trash can is meant to contain the waste?",
          "What part of the trash can is built to keep the garbage inside it?"),
    ),
    "pour": (
        Q("Emptying this trash can into the dumpster, over which edge do the scraps slide out?",
          "When I tip the bin into the dumpster, what edge does the garbage tumble over?"),
        Q("Which part of the bin should I tilt toward the big recycling cart when dumping it?",
          "Dumping the small bin into the large recycling cart, which edge do I angle toward it?"),
        Q("The trash can filled with rainwater; where does the water spill out when I tip it over?",
          "Rain collected in the trash can; from which part does it run out as I tilt the can?"),
        Q("Which edge of the bin should a robot hold over the truck's hopper to empty it?",
          "To empty the bin into the collection truck, which edge does the robot place over the "
          "hopper?"),
        Q("After mopping, I tip the dirty water out of this bin; which edge does it run over?",
          "Which edge of the bin does the grimy mop water flow across as I dump it?"),
        Q("When I shake the last bits of rubbish out, which top edge of the can do they tumble "
          "past?",
          "Knocking the final scraps out of the can, over what top edge do they fall?"),
        Q("Where is the lip of the trash can that the waste crosses when the can is emptied?",
          "Which lip of the trash can does the garbage pass over when it is dumped out?"),
        Q("Which part of the trash can should I pour the cold fireplace ashes out from?",
          "Getting rid of cold ashes kept in the can, over which edge do I pour them?"),
        Q("Rinsing the bin with the hose, which edge do I tilt it over to drain it?",
          "After hosing out the bin, which edge should face down so the water can drain?"),
        Q("Which top edge of the bin should I wipe so gunk doesn't drip down the outside after "
          "dumping it?",
          "Once the bin is emptied, where along its top should I wipe to stop grime running down?"),
    ),
    "open": (
        Q("My hands are full of vegetable scraps; which part of the trash can must lift so I can "
          "drop them in?",
          "Carrying an armful of peelings, what part of the bin has to swing up before I can toss "
          "them?"),
        Q("Which part of the bin do I flip up to throw away the coffee grounds?",
          "To dump the used coffee grounds, what part of the bin gets flipped back?"),
        Q("Raccoons keep raiding the garbage; which part of the can should I strap shut with a "
          "bungee cord?",
          "To stop raccoons getting at the garbage, what part of the can do I tie down?"),
        Q("When I step on the pedal, which part of this trash can swings up?",
          "Pressing the foot pedal of the trash can makes which part rise?"),
        Q("Which part of the trash can should a robot lift before throwing away a candy wrapper?",
          "Before tossing a wrapper, what part of the bin must the robot raise out of the way?"),
        Q("To keep the smell in, which part of the bin should be shut after I toss the fish bones?",
          "After throwing out fish bones, which part of the bin must close to trap the odor?"),
        Q("Which part of the trash can swings on its hinge when I shove waste through the top?",
          "Pushing rubbish in from above, what hinged part of the trash can flaps inward?"),
        Q("Which part of the trash can do I open to throw something away?",
          "To get rubbish into the trash can, what part of it do I open up?"),
        Q("Flies keep getting into the bin; which part did someone leave propped up?",
          "The bin is full of flies; what part of it was probably left raised?"),
        Q("On a sensor trash can, which part lifts by itself when I wave my hand above it?",
          "Waving a hand over the motion sensor bin makes which part of it rise automatically?"),
    ),
}
