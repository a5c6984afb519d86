"""Reasoning questions for Microwave."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "open": (
        Q("The timer beeped; what do I pull on the microwave to take out my soup?",
          "My soup is ready; which part of the microwave has to come away so I can get at it?"),
        Q("Which part of the microwave should I swing aside to put in a frozen dinner?",
          "Before heating a frozen meal, what part of the microwave must I get out of the way?"),
        Q("Steam may rush out; which part of the microwave should I move slowly after making "
          "popcorn?",
          "After popping corn, what part of the microwave do I ease aside carefully to avoid the "
          "steam?"),
        Q("A robot wants to get the mug out of the microwave; which part does it pull first?",
          "For the robot to fetch the cup from the microwave, what must it swing out?"),
        Q("The microwave won't start because something is ajar; which part should I shut firmly?",
          "My microwave refuses to run until which part is properly closed?"),
        Q("Which part of the microwave has the grip I tug to check on my leftovers?",
          "To peek at the reheating leftovers, which part of the microwave do I tug?"),
        Q("The kids should not use the microwave alone; which part needs a child lock?",
          "To stop young children from using the microwave, where would a safety latch go?"),
        Q("Halfway through defrosting I must flip the meat; which part of the microwave do I pull?",
          "To turn the thawing chicken over midway, what part of the microwave do I swing back?"),
        Q("After scrubbing it, which part of the microwave should I leave open to air out the "
          "smell?",
          "To let the cleaned microwave dry, what part do I keep ajar for a while?"),
        Q("Where on the microwave is the see-through panel I swing out to reach inside?",
          "Which part of the microwave, the one with a small window, swings away so I can reach my "
          "food?"),
    ),
    "contain": (
        Q("Where do I put the bowl of soup to heat it in the microwave?",
          "Which part of the microwave should the soup bowl go in for warming?"),
        Q("Which part of the microwave does the popcorn bag sit in while it pops?",
          "When making popcorn, where in the microwave does the bag go?"),
        Q("Something exploded while reheating; which part of the microwave needs scrubbing?",
          "Sauce splattered everywhere while heating; what part of the microwave must I wipe out?"),
        Q("Will this big casserole dish fit? That depends on which part of the microwave?",
          "Whether my large baking dish fits is decided by what part of the microwave?"),
        Q("Which part of the microwave should a metal fork never be left in?",
          "Where inside the microwave must I never leave metal forks or spoons?"),
        Q("A robot must place a frozen burrito for heating; which part of the microwave should it "
          "set it in?",
          "Where should the robot put the frozen burrito so the microwave can heat it?"),
        Q("To get rid of a fishy smell, where in the microwave do I set a bowl of lemon water?",
          "A bowl of lemon water can freshen up which part of the microwave?"),
        Q("Which part of the microwave spins my plate around while it cooks?",
          "Where in the microwave does my dinner plate rotate as it heats?"),
        Q("I'm melting butter in a cup; where in the microwave does the cup go?",
          "To soften butter in a mug, which part of the microwave does it go inside?"),
        Q("Which part of the microwave lights up so I can watch my food warming?",
          "What part of the microwave is lit while my meal heats, letting me see it?"),
    ),
    "support": (
        Q("My kitchen is tiny; where on the microwave could I rest a fruit bowl?",
          "Short on counter space, which part of the microwave could a fruit basket rest on?"),
        Q("Where on the microwave could I set a small toaster if counter space runs out?",
          "With no free counter left, what part of the microwave might hold a little toaster?"),
        Q("The cat loves to nap on the warm microwave; which part is she lying on?",
          "Where on the microwave does my cat curl up for her afternoon nap?"),
        Q("I stacked cookbooks on the microwave; which part is bearing their weight?",
          "Which part of the microwave holds up the pile of recipe books I put on it?"),
        Q("Which part of the microwave could a robot use as a shelf to park a tray for a moment?",
          "Where on the microwave could a robot briefly set down a tray it is carrying?"),
        Q("I need a spot for my phone while the food heats; which flat part of the microwave "
          "works?",
          "While waiting for lunch, where on the microwave can my phone lie?"),
        Q("Where on the microwave do people usually leave the takeout menus and mail?",
          "Which part of the microwave tends to collect a pile of letters and menus?"),
        Q("Where on the microwave could a small spice rack stand?",
          "Which surface of the microwave might hold a compact rack of spices?"),
        Q("To keep a small potted plant on the microwave, which part should it stand on?",
          "Where on the microwave could I put a little houseplant without it falling off?"),
        Q("Which part of the microwave might dent if I pile too many heavy things on it?",
          "What part of the microwave could bend if I stack too much weight on it?"),
    ),
}
