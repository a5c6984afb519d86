"""Reasoning questions for Scissors."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "grasp": (
        Q("Where do my thumb and fingers go when I use these scissors to trim a photo?",
          "Which parts of the scissors do I slip my thumb and fingers into before trimming a "
          "photo?"),
        Q("I'm handing these scissors to a child; which part should the child take hold of?",
          "Passing the scissors to a kid, what part do I let them take so they stay safe?"),
        Q("These scissors rub my knuckles raw; which part should I pad with tape for comfort?",
          "To cushion my sore knuckles, which part of the scissors do I cover with tape?"),
        Q("Where should a robot gripper hold these scissors so the sharp edges stay clear of it?",
          "To keep away from the sharp edges, where does the robot's gripper take the scissors?"),
        Q("I'm left-handed; which part of these scissors is molded to fit my hand and fingers?",
          "As a lefty, what part of the scissors is shaped around the fingers of one hand?"),
        Q("To hang these scissors on a pegboard hook, which part slips over the hook?",
          "Storing the scissors on a wall hook, which looped part goes over the peg?"),
        Q("My fingers are too thick for these scissors; which part feels too tight?",
          "Which part of the scissors pinches my big fingers because it is too small?"),
        Q("Where should I grasp the scissors to work them open and shut while snipping paper?",
          "To make the scissors open and close as I snip paper, where do I hold them?"),
        Q("Which part of the scissors do I squeeze together with my hand to make them close?",
          "To bring the scissors shut, what part do my fingers squeeze toward each other?"),
        Q("Which part of these scissors has a rubber coating so they don't slip from a sweaty "
          "hand?",
          "So sweaty fingers won't lose them, where on the scissors is the rubbery grip?"),
    ),
    "cut": (
        Q("Which part of the scissors should touch the ribbon when I trim it for a gift?",
          "Trimming gift ribbon, what part of the scissors does the ribbon go between?"),
        Q("I want to snip a coupon out of the newspaper; which part of the scissors does the work?",
          "Clipping a coupon from the paper, which part of the scissors goes through the page?"),
        Q("These scissors chew fabric instead of slicing it; which part needs sharpening?",
          "The scissors now mangle cloth; which part of them should be honed?"),
        Q("When the barber trims my bangs with these scissors, where do the hairs get caught?",
          "As my fringe is trimmed with these scissors, between which parts do the hairs pass?"),
        Q("To get into a plastic clamshell package, which part of the scissors should bite the "
          "plastic?",
          "Tearing into stiff blister packaging, what part of the scissors has to chew through "
          "it?"),
        Q("Which part of the scissors gets gummy and needs wiping after snipping sticky tape?",
          "After going through packing tape, what part of the scissors is left sticky?"),
        Q("Using kitchen scissors to cut pizza, which part should go through the crust?",
          "When slicing a pizza with kitchen shears, what part passes through the dough?"),
        Q("Which long edges of the scissors come together to sever a thread?",
          "To snap a loose thread in two, which sharp edges of the scissors meet?"),
        Q("Trimming a rose stem with these scissors, where along them should the stem be placed?",
          "For a clean snip of a flower stem, where on the scissors do I put the stem?"),
        Q("Which part of the scissors slices through wrapping paper as I glide them along?",
          "Gliding the scissors through gift paper, which part is doing the slicing?"),
    ),
    "stab": (
        Q("I need to poke a hole in this cardboard with the scissors; which part goes in first?",
          "To punch a small hole in cardboard using the scissors, what part do I push through?"),
        Q("Which part of the scissors makes running with them dangerous because it could jab "
          "someone?",
          "Kids shouldn't run holding scissors; which part of them could pierce a person?"),
        Q("To puncture the plastic film on a microwave meal, which part of the scissors should I "
          "use?",
          "Which part of the scissors do I use to prick holes in the film over a ready meal?"),
        Q("Where on these scissors should I put a cap so they don't pierce my pencil case?",
          "So the scissors won't poke through my pencil pouch, which part gets a protective cap?"),
        Q("Before snipping a buttonhole, which part of the scissors do I push into the fabric to "
          "start?",
          "To begin a buttonhole, what part of the scissors first punctures the cloth?"),
        Q("The scissors fell and stuck upright in the wooden floor; which part hit the floor?",
          "Dropped scissors lodged themselves in the floorboards; which part dug in?"),
        Q("Which part of these scissors should point down when I carry them through a crowd?",
          "Walking through a crowded room with scissors, which end do I aim at the floor?"),
        Q("To pop a balloon with these scissors, which part should I jab it with?",
          "Which part of the scissors do I prod a balloon with to burst it?"),
        Q("Which part of the scissors could stab my hand if I reach into the drawer carelessly?",
          "Rummaging blindly in the drawer, what part of the scissors might stab me?"),
        Q("I need a tiny extra hole in my leather belt; which part of the scissors do I twist into "
          "it?",
          "To bore a new notch in a leather belt, which part of the scissors do I drill in?"),
    ),
}
