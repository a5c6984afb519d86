"""Reasoning questions for Faucet."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "grasp": (
        Q("I need to swing the faucet over to the other side of the double sink; which part do I "
          "hold?",
          "To send the tap's stream over to the second basin, where should my hand take hold of "
          "it?"),
        Q("Which part of the faucet do I hold to aim the water into a tall stockpot?",
          "Filling a big pot, where on the tap should my hand go to point the stream into it?"),
        Q("This kitchen faucet has a pull-down sprayer; which part do I take in my hand to rinse "
          "the dishes?",
          "To rinse plates with the detachable spray head, what part of the tap do I pick up and "
          "hold?"),
        Q("I'm screwing a new aerator onto the tip; which part of the faucet should my other hand "
          "steady?",
          "While fitting a fresh aerator, where do I hold the tap so it does not wobble?"),
        Q("A robot must pick up this loose faucet from the workbench; where is the best place to "
          "hold it?",
          "This tap is lying unmounted on a bench; which part should a gripper close on to pick it "
          "up?"),
        Q("The faucet keeps swinging off to one side of the sink; which part should I hold to set "
          "it back?",
          "My tap has drifted off-center over the sink; where do I take hold of it to line it up "
          "again?"),
        Q("Where do I hold the faucet while I scrub limescale off the end where the water comes "
          "out?",
          "Cleaning hard-water crust from the tap, which part do I steady as I scour the outlet?"),
        Q("The tall faucet is in the way of washing a big baking tray; which part do I hold to "
          "swivel it aside?",
          "A large tray won't fit under the tap; where do I take it to rotate it out of the way?"),
        Q("When I carry this new faucet home from the hardware store without its box, where do I "
          "hold it?",
          "Bringing the unboxed tap back from the shop, which part is best to carry it by?"),
        Q("While I tighten the nut under the sink, which part of the faucet should a helper hold "
          "so it won't spin?",
          "A friend must stop the tap from rotating as I fasten it from below; where should they "
          "grip it?"),
    ),
    "open": (
        Q("I want to wash my hands; which part of the faucet do I move to get the water running?",
          "To start the water flowing for handwashing, what part of the tap do I work?"),
        Q("The water coming out is scalding; which part of the faucet do I adjust to make it "
          "cooler?",
          "Where on the tap do I change the setting when the water comes out far too hot?"),
        Q("My hands are covered in raw chicken; which part of the faucet can I nudge with my wrist "
          "to start the water?",
          "With greasy, raw-meat fingers, what part of the tap should my wrist bump to get water "
          "flowing?"),
        Q("The faucet keeps dripping all night; which part do I turn more firmly to stop it?",
          "Where do I tighten the tap so that the overnight drip finally stops?"),
        Q("I want to save water while brushing my teeth; which part of the faucet shuts the flow "
          "off?",
          "To avoid wasting water as I brush, what part of the tap lets me stop the stream?"),
        Q("Which part of the faucet should a robot rotate so it can fill the kettle?",
          "A robot filling the kettle needs the water on; what part of the tap does it twist?"),
        Q("My toddler wants to turn on the water by himself; which part of the faucet should he "
          "reach for?",
          "Teaching a small kid to get water from the tap, which part should he learn to use?"),
        Q("For a glass of cold water, which part of the faucet do I swing toward the blue side?",
          "Where is the bit of the tap I swing over to the cold setting for a chilly drink?"),
        Q("Leaving the bathroom, I notice the faucet is still running; which part stops it?",
          "The tap was left on; what part do I use to shut the water off?"),
        Q("In a hospital sink you start the water with your elbow; which part of this faucet do "
          "you bump?",
          "Surgeons get the water going with an elbow; what part of the tap would they knock?"),
    ),
}
